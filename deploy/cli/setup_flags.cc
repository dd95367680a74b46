#include "deploy/cli/setup_flags.h"

#include "deploy/cli/cli_checks.h"

#include "agent/controller.h"
#include "synth/synthesis.h"
#include "world/microscopic.h"
#include "world/agent_world.h"

namespace flotilla::deploy {

void AddSwarmFlags(CLI::App& cmd, SimOverrides& o) {
  cmd.add_option("--algo", o.algorithm, "Synthesize with this algorithm (singleton, linchpin, gs, rgs)");
  cmd.add_option("--smax", o.smax, "S_max for gs and rgs (default " + std::to_string(synth::SynthOptions{}.smax) + ")");
  cmd.add_option("--modules", o.modules,
                 "Robots in the swarm (default " + std::to_string(world::MicroOptions{}.modules) + ")");
  cmd.add_option("--seed", o.seed,
                 "Seed of every draw (encounters, links, the robots'): the same seed gives the same results");
}

void AddLinkFlags(CLI::App& cmd, SimOverrides& o, const std::string& scope) {
  const world::AgentOptions agents;
  const agent::ControllerOptions controller;
  auto help = [&](const std::string& text) {
    if (scope.empty()) return text;
    std::string lower = text;
    lower[0] = static_cast<char>(std::tolower(static_cast<unsigned char>(lower[0])));
    return scope + lower;
  };
  cmd.add_option("--encounter-rate", o.encounter_rate_hz,
                 help("Encounters per simulated second, whole swarm (default " + HelpNumber(agents.encounter_rate_hz) + ")"));
  cmd.add_option("--link-delay", o.link_delay,
                 help("Per-hop delay: S, const:S, uniform:LO,HI, normal:M,SD, exp:M, samples:FILE (default 0)"));
  cmd.add_option("--loss", o.loss, help("Probability a link message is lost"));
  cmd.add_option("--duplication", o.duplication, help("Probability a link message arrives twice"));
  cmd.add_option("--reordering", o.reordering, help("Probability a link message is overtaken"));
  cmd.add_option("--link-rate", o.link_rate_hz, help("Link messages per second per connector (0: no limit)"));
  cmd.add_option("--unlink-rate", o.unlink_rate_hz,
                 help("Unlink attempts per bond per second (default: the encounter model's own rate)"));
  cmd.add_option("--retry", o.retry_s,
                 help("Retransmission interval, simulated seconds (default " + HelpNumber(controller.retry_s) + ")"));
  cmd.add_option("--latch-timeout", o.latch_timeout_s,
                 help("Simulated seconds a contact may wait for both robots (default " + HelpNumber(agents.latch_timeout_s) +
                      ")"));
  cmd.add_option("--protocol", o.protocol,
                 help("Plain (default) or locked (links wait for quiescent sub-assemblies: no stale-label firings)"));
  cmd.add_option("--schedule", o.schedule_path,
                 help("Interventions from this file (a Schedule textproto) instead of the scenario's: link changes "
                      "and kills at simulated times (docs/interventions.md)"));
}

}  // namespace flotilla::deploy
