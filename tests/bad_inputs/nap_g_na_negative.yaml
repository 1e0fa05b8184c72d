version: 1
neurons:
  a: {nap: {G_Na: "-1 uS"}}
