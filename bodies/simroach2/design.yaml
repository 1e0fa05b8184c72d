# Design choices for SimRoach2 that `sns design tune` and the walking network share.
# The PI joint controllers (networks/lib/pi_controller.yaml, paper Fig. 4) use C = 2 nF
# (tau = 2 ms) instead of the library's 5 nF: with 5 ms neurons the signal path
# CP/PP -> error -> motor neuron -> muscle is too slow for the paper's 20 ms rise-time target
# (median 28.2 ms after tuning), with 2 ms neurons the tuned median is 20.3 ms.
# The paper does not state its controller time constants.
doc: "SimRoach2 controller settings used by the design tools."
pi_params:
  C: "2 nF"
