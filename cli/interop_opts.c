/* interop_opts.c - the options import and export share (interop_opts.h). */
#include "interop_opts.h"

#include <stdio.h>
#include <string.h>

#include "options.h"

static int bad(const char *command, const char *fmt, const char *value) {
    fputs("offc: ", stderr);
    fprintf(stderr, fmt, value);
    fprintf(stderr, "\nTry 'offc %s --help' for more information.\n", command);
    return -1;
}

int cli_interop_option(const char *command, int argc, char **argv, int *i, npsoff_interop_options *o) {
    char *v;
    if ((v = cli_option_value(argc, argv, i, "--units")) != NULL) {
        if (npsoff_length_unit(v) == 0)
            return bad(command,
                       "'%s' is not a length unit offc knows: meters, centimeters, millimeters, kilometers, "
                       "inches, feet, yards, miles (or m, cm, mm, km, in, ft, yd, mi)",
                       v);
        o->units = v;
        return 1;
    }
    if ((v = cli_option_value(argc, argv, i, "--up")) != NULL) {
        if ((o->up = npsoff_axis_parse(v)) == NPSOFF_AXIS_DEFAULT)
            return bad(command, "'%s' is not an axis: +x, -x, +y, -y, +z or -z", v);
        return 1;
    }
    if ((v = cli_option_value(argc, argv, i, "--forward")) != NULL) {
        if ((o->forward = npsoff_axis_parse(v)) == NPSOFF_AXIS_DEFAULT)
            return bad(command, "'%s' is not an axis: +x, -x, +y, -y, +z or -z", v);
        return 1;
    }
    if ((v = cli_option_value(argc, argv, i, "--scale")) != NULL) {
        double s;
        if (!cli_parse_number(v, NULL, &s) || !(s > 0))
            return bad(command, "--scale needs a positive number, not '%s'", v);
        o->scale = s;
        return 1;
    }
    if ((v = cli_option_value(argc, argv, i, "--name")) != NULL) {
        if (!*v) return bad(command, "%s needs a name", "--name");
        o->name = v;
        return 1;
    }
    return 0;
}

void cli_interop_notes(const char *name, const npsoff_interop_result *r) {
    for (size_t i = 0; i < r->nnotes; i++)
        fprintf(stderr, "%s: note: %s\n", name, r->notes[i]);
}
