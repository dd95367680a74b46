# The graph-grammar formalism and the synthesis algorithms. No I/O formats,
# no transport: everything here is a pure function of its inputs.
add_library(flotilla_synth STATIC
  analysis.cc
  gs.cc
  gs_rulesets.cc
  invariants.cc
  label.cc
  linchpin.cc
  rgs.cc
  rule.cc
  rule_text.cc
  random_tree.cc
  ruleset.cc
  schedule.cc
  shape_id.cc
  status.cc
  structure.cc
  synthesis.cc
  target.cc
  target_state.cc
  verify.cc
)
target_include_directories(flotilla_synth PUBLIC ${PROJECT_SOURCE_DIR})
flotilla_warnings(flotilla_synth)
