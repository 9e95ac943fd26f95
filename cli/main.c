/* main.c - the offc command line: find the command and run it, or print help or the version. */
#include <errno.h>
#include <stdbool.h>
#include <stdio.h>
#include <string.h>

#include "commands.h"
#include "exitcodes.h"
#include "npsoff/compiler.h"
#include "npsoff/npsoff.h"
#include "suggest.h"

typedef struct command {
    const char *name;
    int (*fn)(int argc, char **argv);
    const char *summary;
    const char *usage;
} command;

static const command commands[] = {
#define COMMAND_ROW(name, summary) {#name, cmd_##name, summary, cmd_##name##_usage},
    CLI_COMMANDS(COMMAND_ROW)
#undef COMMAND_ROW
};
#define NCOMMANDS (sizeof commands / sizeof commands[0])

/* Other names a command answers to: the US spelling of a British one.  An alias is the same
 * command (its argv[0] is the command's own name), listed beside it in `offc --help`. */
static const struct alias {
    const char *name, *command;
} aliases[] = {
    {"normalize", "normalise"},
};
#define NALIASES (sizeof aliases / sizeof aliases[0])

static void general_usage(FILE *f) {
    fputs("usage: offc [--version] [--help] COMMAND [ARGS]\n\nCommands:\n", f);
    for (size_t i = 0; i < NCOMMANDS; i++) {
        fprintf(f, "   %-10s %s", commands[i].name, commands[i].summary);
        for (size_t a = 0; a < NALIASES; a++)
            if (strcmp(aliases[a].command, commands[i].name) == 0) fprintf(f, " (also: %s)", aliases[a].name);
        fputc('\n', f);
    }
    fputs("\nRun 'offc help COMMAND' for the options of one command.\n", f);
}

static const command *find_command(const char *name) {
    for (size_t a = 0; a < NALIASES; a++)
        if (strcmp(aliases[a].name, name) == 0) name = aliases[a].command;
    for (size_t i = 0; i < NCOMMANDS; i++)
        if (strcmp(commands[i].name, name) == 0) return &commands[i];
    return NULL;
}

static int unknown_command(const char *name) {
    const char *names[NCOMMANDS + NALIASES];
    for (size_t i = 0; i < NCOMMANDS; i++)
        names[i] = commands[i].name;
    for (size_t a = 0; a < NALIASES; a++)
        names[NCOMMANDS + a] = aliases[a].name;
    const char *guess = cli_suggest(name, names, NCOMMANDS + NALIASES);
    fprintf(stderr, "offc: '%s' is not an offc command", name);
    if (guess) fprintf(stderr, "; did you mean '%s'?", guess);
    fputs("\nRun 'offc --help' for the list of commands.\n", stderr);
    return CLI_EXIT_USAGE;
}

static bool is_help(const char *arg) { return strcmp(arg, "--help") == 0 || strcmp(arg, "-h") == 0; }

/* --help anywhere among a command's options shows its usage, so no command has to handle it.
 * After "--" it would be a file name. */
static bool wants_help(int argc, char **argv) {
    for (int i = 1; i < argc && strcmp(argv[i], "--") != 0; i++)
        if (is_help(argv[i])) return true;
    return false;
}

/* `offc help [COMMAND]` */
static int help(const char *name) {
    const command *cmd = name ? find_command(name) : NULL;
    if (!name)
        general_usage(stdout);
    else if (cmd)
        fputs(cmd->usage, stdout);
    else
        return unknown_command(name);
    return CLI_EXIT_OK;
}

/* Output that never reached its file is a failure: `offc lint --format=json x.off >/dev/full`
 * must not exit 0. */
static int finish(int status) {
    npsoff_shutdown();
    bool failed = ferror(stdout) != 0;
    if (fflush(stdout) != 0) failed = true;
    if (!failed) return status;
    fprintf(stderr, "offc: cannot write to standard output: %s\n", strerror(errno));
    return CLI_EXIT_USAGE;
}

int main(int argc, char **argv) {
    /* stderr is unbuffered by default: a line at a time keeps thousands of diagnostics fast. */
    setvbuf(stderr, NULL, _IOLBF, BUFSIZ);
    if (argc < 2) {
        general_usage(stderr);
        return CLI_EXIT_USAGE;
    }
    const char *arg = argv[1];
    const command *cmd = find_command(arg);
    int status = CLI_EXIT_OK;
    if (is_help(arg))
        general_usage(stdout);
    else if (strcmp(arg, "--version") == 0)
        printf("offc %s\n", NPSOFF_VERSION_STRING);
    else if (strcmp(arg, "help") == 0)
        status = help(argc > 2 ? argv[2] : NULL);
    else if (arg[0] == '-') {
        fprintf(stderr, "offc: unknown option '%s'\nRun 'offc --help' for usage.\n", arg);
        status = CLI_EXIT_USAGE;
    } else if (!cmd)
        status = unknown_command(arg);
    else if (wants_help(argc - 1, argv + 1))
        fputs(cmd->usage, stdout);
    else {
        argv[1] = (char *)cmd->name; /* an alias runs as the command it names */
        status = cmd->fn(argc - 1, argv + 1);
    }
    return finish(status);
}
