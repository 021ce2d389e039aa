/*
 * tubedem: the command-line program's entry point, which only dispatches to
 * the subcommands (cmd_*.c); `tubedem CMD --help` for each.
 */
#include <stdio.h>
#include <string.h>

#include "cli.h"

static const char *const main_help =
    "usage: tubedem COMMAND [OPTIONS]\n"
    "\n"
    "Discrete element simulation of bendable tubes (Leblicq et al. 2015): the\n"
    "three-point bending test, calibration against measured curves, and a\n"
    "diagnosis of what the model gets wrong.\n"
    "\n"
    "commands:\n"
    "  bend      simulate a bending test (from a measurement file or options)\n"
    "  fit       calibrate the six bending parameters to every test of a file\n"
    "  diagnose  fit, analyse the residuals, name the cause, extend the model\n"
    "  generate  make a synthetic measurement file with a hidden effect (tests)\n"
    "\n"
    "  tubedem COMMAND --help    help on one command\n"
    "  tubedem --version         the library's version\n"
    "\n"
    "Exit status: 0 success, 1 failure (file, simulation), 2 usage error.\n";

int main(int argc, char **argv)
{
  if (argc < 2) {
    fputs(main_help, stderr);
    return EXIT_USAGE;
  }
  const char *c = argv[1];
  static char help_opt[] = "--help";
  char *sub[3] = {NULL, help_opt, NULL};
  if (!strcmp(c, "-h") || !strcmp(c, "--help") || !strcmp(c, "help")) {
    if (!strcmp(c, "help") && argc > 2) {
      /* "tubedem help fit" is "tubedem fit --help" */
      sub[0] = argv[2];
      argv = sub;
      argc = 2;
      c = argv[0];
    } else {
      fputs(main_help, stdout);
      return 0;
    }
  } else {
    argv++;
    argc--;
  }
  if (!strcmp(c, "--version")) {
    printf("tubedem %s\n", tubedem_version());
    return 0;
  }
  if (!strcmp(c, "bend"))
    return cmd_bend(argc, argv);
  if (!strcmp(c, "fit"))
    return cmd_fit(argc, argv);
  if (!strcmp(c, "diagnose"))
    return cmd_diagnose(argc, argv);
  if (!strcmp(c, "generate"))
    return cmd_generate(argc, argv);
  fprintf(stderr, "tubedem: unknown command '%s'\n\n%s", c, main_help);
  return EXIT_USAGE;
}
