version: 1
neurons:
  a: {nap: {G_Na: "1 uS", tau_h_max: "-300 ms"}}
