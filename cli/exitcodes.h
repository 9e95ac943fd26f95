/* exitcodes.h - what offc's exit status means: the only place these numbers are written. */
#ifndef OFFC_EXITCODES_H
#define OFFC_EXITCODES_H

/* Scripts and CI branch on these, so their meanings never change. */
enum cli_exit {
    CLI_EXIT_OK = 0,     /* no errors (warnings allowed) */
    CLI_EXIT_ERRORS = 1, /* an input has errors */
    CLI_EXIT_USAGE = 2,  /* a usage error, or a file that could not be read or written */
    /* plus the signal's number: `offc sim` stopped early by SIGINT (130) or SIGTERM (143), as
     * a shell reports a command a signal ended, its output complete up to the step it stopped */
    CLI_EXIT_SIGNAL = 128
};

#endif
