/* commands.h - the list of offc commands; command NAME is cmd_NAME() in cmd_NAME.c. */
#ifndef OFFC_COMMANDS_H
#define OFFC_COMMANDS_H

/* One line per command, in the order `offc --help` lists them.  main.c builds its command
 * table from this list, so adding a command is one line here plus its cmd_NAME.c. */
#define CLI_COMMANDS(X)                                                                                      \
    X(lint, "check NPSOFF files and report their problems")                                                  \
    X(info, "show what offc knows about an object: mass properties, bounds, forces")                         \
    X(normalise, "rewrite a file into other units, keeping its comments and layout")                         \
    X(convert, "convert between NPSOFF text (.off) and the binary form (.offb)")                             \
    X(import, "import a model from OBJ, STL, PLY, glTF, Geomview OFF and more as an NPSOFF object")          \
    X(export, "export an object to glTF/GLB (physics included), OBJ+MTL, STL or PLY")                        \
    X(sim, "step objects in the runtime and print their motion: does it fly?")                               \
    X(mover, "the Mover Tool: see, tune and place forces on objects in the browser, save them back")         \
    X(dis, "listen to a DIS exercise and print its entities, dead-reckoned")

/* A command gets its own name as argv[0] and returns the exit status (exitcodes.h).  Its usage
 * text is what `offc help NAME` and `offc NAME --help` print. */
#define CLI_DECLARE_COMMAND(name, summary)                                                                   \
    int cmd_##name(int argc, char **argv);                                                                   \
    extern const char cmd_##name##_usage[];
CLI_COMMANDS(CLI_DECLARE_COMMAND)
#undef CLI_DECLARE_COMMAND

#endif
