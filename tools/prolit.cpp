// prolit: light-field datasets of transparent objects. Thin entry point; see `prolit --help`.
#include "commands.h"

#include <prolit/core/error.h>
#include <prolit/version.h>

#include <fmt/format.h>

#include <exception>

int main(int argc, char** argv) {
  CLI::App app{"prolit " PROLIT_VERSION ": ray-traced light fields of glass objects with exact labels"};
  app.set_version_flag("--version", PROLIT_VERSION);
  app.require_subcommand(1);
  prolit::cli::registerRender(app);
  prolit::cli::registerBench(app);
  prolit::cli::registerAssets(app);
  prolit::cli::registerDataset(app);
  prolit::cli::registerEstimator(app);
  prolit::cli::registerNetwork(app);
  prolit::cli::checkNumbersStrictly(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const prolit::Error& e) {
    fmt::print(stderr, "prolit: error: {}\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    fmt::print(stderr, "prolit: error: {}\n", e.what());
    return 1;
  }
  return 0;
}
