# a force where a stiffness is expected
body: ../../../bodies/simroach2/simroach2.urdf
import: ../../../bodies/simroach2/generated/params.yaml
time: {physics: "0.1 ms", neural: "0.05 ms"}
muscle_defaults:
  k_se: "45 N"
  k_pe: "11.24 N/m"
  b: "0.1 N*s/m"
  S_m: "0.4 /mV"
  x_off: "-50 mV"
