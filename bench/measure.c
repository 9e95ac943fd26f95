/* measure.c - runs a command and prints its wall time, peak memory and exit status:
 * "SECONDS KILOBYTES STATUS"; with --cpu first, its CPU time (user and system) too:
 * "SECONDS KILOBYTES CPU_SECONDS STATUS".  The command's own output goes to /dev/null.
 * usage: measure [--cpu] CMD [ARG...] */
#define _GNU_SOURCE
#include <fcntl.h>
#include <stdio.h>
#include <sys/resource.h>
#include <sys/time.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <string.h>

int main(int argc, char **argv) {
    int cpu = argc > 1 && strcmp(argv[1], "--cpu") == 0;
    argc -= cpu;
    argv += cpu;
    if (argc < 2) return 2;
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    pid_t pid = fork();
    if (pid < 0) return 2;
    if (pid == 0) {
        int null = open("/dev/null", O_WRONLY);
        dup2(null, 1);
        dup2(null, 2);
        execvp(argv[1], argv + 1);
        _exit(127);
    }
    int status;
    struct rusage ru;
    if (wait4(pid, &status, 0, &ru) != pid) return 2;
    clock_gettime(CLOCK_MONOTONIC, &t1);
    double secs = (double)(t1.tv_sec - t0.tv_sec) + (double)(t1.tv_nsec - t0.tv_nsec) / 1e9;
    int rc = WIFEXITED(status) ? WEXITSTATUS(status) : 128;
    double used = (double)ru.ru_utime.tv_sec + (double)ru.ru_utime.tv_usec / 1e6 +
                  (double)ru.ru_stime.tv_sec + (double)ru.ru_stime.tv_usec / 1e6;
    if (cpu)
        printf("%.6f %ld %.6f %d\n", secs, ru.ru_maxrss, used, rc);
    else
        printf("%.6f %ld %d\n", secs, ru.ru_maxrss, rc);
    return 0;
}
