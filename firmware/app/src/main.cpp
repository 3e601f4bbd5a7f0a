// stereoweighd: the appliance daemon and its offline subcommands.
#include <malloc.h>

#include <CLI/CLI.hpp>
#include <iostream>

#include "cli/disparity_cmd.hpp"
#include "cli/measure_cmd.hpp"
#include "cli/params_cmd.hpp"
#include "cli/run_cmd.hpp"
#include "cli/version_cmd.hpp"
#include "exit_codes.hpp"

int main(int argc, char** argv) {
  // The measuring cycle frees and reallocates the same large buffers every
  // few seconds; keep freed memory in the heap (mmap threshold at its 32 MB
  // maximum, no trimming) instead of returning it to the kernel and paying
  // the page faults again. Larger buffers live in reused workspaces.
  // One arena for every thread: a buffer a worker allocates otherwise
  // comes from that thread's own arena, whose freed memory the next frame's
  // allocations on other threads cannot reuse (measured at 1.6 MP: the
  // refinement's two images, made on two threads, 5.1 -> 1.2 ms).
  mallopt(M_ARENA_MAX, 1);
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  CLI::App app{"stereoweighd — stereo-vision weigher"};
  app.require_subcommand(0, 1);
  bool version = false;
  app.add_flag("--version", version, "print version, git hash, build type and SIMD target");
  int exit_code = 0;
  sw::app::add_disparity_command(app, exit_code);
  sw::app::add_measure_command(app, exit_code);
  sw::app::add_run_command(app, exit_code);
  sw::app::add_check_config_command(app, exit_code);
  sw::app::add_params_command(app, exit_code);
  app.add_subcommand("exit-codes", "the exit codes of every command, as a Markdown table")->callback([] {
    sw::app::print_exit_codes(std::cout);
  });
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int printed = app.exit(e);  // the message (or the help, which is 0)
    return printed == 0 ? sw::app::kExitDone : sw::app::kExitUsage;
  }
  if (version || app.get_subcommands().empty()) {
    sw::app::print_version(std::cout);
    return 0;
  }
  return exit_code;
}
