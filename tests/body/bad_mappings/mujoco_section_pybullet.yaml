# MuJoCo settings in a mapping whose engine is PyBullet
body: ../../../bodies/simroach2/simroach2.urdf
import: ../../../bodies/simroach2/generated/params.yaml
time: {physics: "0.5 ms", neural: "0.1 ms"}
mujoco: {joint_damping: mujoco}
muscle_defaults: {k_se: "45 N/m", k_pe: "11.24 N/m", b: "0.1 N*s/m", S_m: "0.4 /mV", x_off: "-50 mV"}
