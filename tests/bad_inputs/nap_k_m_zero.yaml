version: 1
neurons:
  a: {nap: {G_Na: "1 uS", K_m: 0}}
