version: 1
neurons:
  a: {nap: {G_Na: "1 uS", E_Na: "50 mV", dE_Na: "110 mV"}}
