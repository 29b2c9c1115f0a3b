# diagnostic_aggregator's analyzers for the team omnid1,omnid2,omnid3: written by omnid diagnostics-config
analyzers:
  omnid1:
    expected:
    - omnid1/delta
    - omnid1/safety
    path: omnid1
    startswith:
    - omnid1/
    timeout: 5.0
    type: diagnostic_aggregator/GenericAnalyzer
  omnid2:
    expected:
    - omnid2/delta
    - omnid2/safety
    path: omnid2
    startswith:
    - omnid2/
    timeout: 5.0
    type: diagnostic_aggregator/GenericAnalyzer
  omnid3:
    expected:
    - omnid3/delta
    - omnid3/safety
    path: omnid3
    startswith:
    - omnid3/
    timeout: 5.0
    type: diagnostic_aggregator/GenericAnalyzer
  simulator:
    path: Simulator
    startswith:
    - sim/
    timeout: 5.0
    type: diagnostic_aggregator/GenericAnalyzer
  team:
    name:
    - team
    path: Team
    timeout: 5.0
    type: diagnostic_aggregator/GenericAnalyzer
pub_rate: 1.0
