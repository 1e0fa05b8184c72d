version: 1
simulation: {dt: "-1 ms"}
