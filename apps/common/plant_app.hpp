#pragma once
// The per-plant program, `plantkit-<plant> <subcommand> ...`: the same subcommands for every
// plant, one file each in common/commands/ (step and impulse share one, as do bode and nyquist).

#include <memory>
#include <string>
#include <vector>

#include "common/commands/batch.hpp"
#include "common/commands/bode.hpp"
#include "common/commands/compare.hpp"
#include "common/commands/discretize.hpp"
#include "common/commands/linearize.hpp"
#include "common/commands/lqr.hpp"
#include "common/commands/margin.hpp"
#include "common/commands/place.hpp"
#include "common/commands/pzmap.hpp"
#include "common/commands/roa.hpp"
#include "common/commands/simulate.hpp"
#include "common/commands/step.hpp"
#include "plantkit/version.hpp"

namespace plantkit::apps {

template <ParametrizedPlant P>
int plant_main(int argc, char** argv, const PlantAppSpec& spec) {
  CLI::App app{spec.description, spec.program};
  app.set_version_flag("--version", version_line());
  app.require_subcommand(1);
  std::vector<std::unique_ptr<Command>> commands;
  commands.push_back(std::make_unique<LinearizeCommand<P>>(app, spec));
  commands.push_back(std::make_unique<LqrCommand<P>>(app, spec));
  commands.push_back(std::make_unique<PlaceCommand<P>>(app, spec));
  commands.push_back(std::make_unique<SimulateCommand<P>>(app, spec));
  commands.push_back(std::make_unique<DiscretizeCommand<P>>(app, spec));
  commands.push_back(std::make_unique<FrequencyCommand<P>>(app, spec, false));
  commands.push_back(std::make_unique<FrequencyCommand<P>>(app, spec, true));
  commands.push_back(std::make_unique<MarginCommand<P>>(app, spec));
  commands.push_back(std::make_unique<TimeResponseCommand<P>>(app, spec, false));
  commands.push_back(std::make_unique<TimeResponseCommand<P>>(app, spec, true));
  commands.push_back(std::make_unique<PzmapCommand<P>>(app, spec));
  commands.push_back(std::make_unique<CompareCommand<P>>(app, spec));
  commands.push_back(std::make_unique<RoaCommand<P>>(app, spec));
  commands.push_back(std::make_unique<BatchCommand<P>>(app, spec));
  return run_program(app, argc, argv, [&]() -> std::string {
    for (const auto& c : commands)
      if (c->parsed()) return c->run();
    throw UsageError("a subcommand is needed (see --help)");
  });
}

}  // namespace plantkit::apps
