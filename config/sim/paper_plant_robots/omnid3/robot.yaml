# omnid3 of sim/paper_plant.yaml: its own parameters over config/omnid.yaml (team_sim.launch's
# robots_dir).  Its emulated microcontrollers report these serial numbers (omnid.sim.team).
devices:
  delta_serial: 3
  base_serial: 103
