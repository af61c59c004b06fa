// vrquad: the command-line front end of the studies. Exit status: 0 all expectations met,
// 1 an expected order was missed, 2 bad usage or input, 3 any other failure.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <iostream>
#include <stdexcept>
#include <string>

#include <vrquad/raycast/cast/packet.hpp>

#include "bench.hpp"
#include "mutations.hpp"
#include "refinement.hpp"
#include "render_verify.hpp"
#include "reproduce.hpp"
#include "stability.hpp"
#include "table1.hpp"
#include "vtk.hpp"

int main(int argc, char** argv) {
  // Line-buffered when written to a file or pipe (vrquad reproduce's logs), so a log is current
  // and nothing is lost if the study dies.
  if (!::isatty(STDOUT_FILENO)) std::setvbuf(stdout, nullptr, _IOLBF, 0);
  CLI::App app{"vrquad: discretization-error analysis of volume rendering integral quadratures\n"
               "(Etiene et al., Verifying Volume Rendering Using Discretization Error Analysis)"};
  std::string kernels;
  for (const auto& isa : vrquad::packet_isas()) kernels += (kernels.empty() ? "" : ", ") + isa;
  app.set_version_flag("--version", "vrquad " VRQUAD_VERSION "\npacket kernel: " + vrquad::packet_isa() +
                                        " (this CPU runs: " + kernels + ")");
  app.require_subcommand(1);
  int result = 0;
  vrquad::studies::add_table1(app, result);
  vrquad::studies::add_render_verify(app, result);
  vrquad::studies::add_refinement(app, result);
  vrquad::studies::add_mutations(app, result);
  vrquad::studies::add_stability(app, result);
  vrquad::studies::add_vtk(app, result);
  vrquad::studies::add_bench(app, result);
  vrquad::studies::add_reproduce(app, result);
  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {  // --help
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  } catch (const std::invalid_argument& e) {
    std::cerr << "vrquad: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "vrquad: " << e.what() << "\n";
    return 3;
  }
  return result;
}
