# The paper's Table 1 (real Franka Research 3), the reference of `touch-table1`.
# success is a fraction; mean / std are attempts (touches); time_s is the average time per
# experiment; null where the paper gives no number.
citation: >-
  B. Nemec, M. Simonic, A. Ude, "Active Touch Sensing for Robust Hole Detection in Assembly
  Tasks", Sensors 25(15):4567, 2025, Table 1 (Sec. 4.1-4.3; Fig. 10 gives the random search
  as mean 60, std 45.5).
s_per_touch_real: 1.9  # s: Table 1's 11.1 s for 5.83 touches (Sec. 4.1)
rows:
  audio_random:
    experiment: "Audio pin, random search (0.2 mm grid over 4 x 4 cm, no point twice)"
    paper: {trials: 100, success: 1.0, mean: 37.37, std: 36.55, time_s: 71.0}
  audio_alg1:
    experiment: "Audio pin, Algorithm 1 (known object height)"
    paper: {trials: 100, success: 1.0, mean: 5.83, std: 2.04, time_s: 11.1}
  audio_alg2:
    experiment: "Audio pin, Algorithm 2 + 1 (height estimation)"
    paper: {trials: 100, success: 1.0, mean: 6.37, std: 2.53, time_s: 12.8}
  audio_noisy_det:
    experiment: "Audio pin, noisy (1.2 x displacement), deterministic"
    paper: {trials: 100, success: 0.85, mean: 6.78, std: 3.0, time_s: 12.1}
  audio_noisy_prob:
    experiment: "Audio pin, noisy (1.2 x displacement), probabilistic (N_d = 20, sigma_d = 20)"
    paper: {trials: 100, success: 1.0, mean: 6.76, std: 2.32, time_s: 12.8}
  taskboard_probe:
    experiment: "Task Board probe, Algorithm 1 (4 mm hole, insertion along x)"
    paper: {trials: 100, success: 1.0, mean: 4.07, std: 1.18, time_s: 8.7}
  taskboard_connector:
    experiment: "Task Board connector, continuous spiral + registration"
    paper: {trials: 20, success: 1.0, mean: null, std: null, time_s: 7.8}
