# Eight short launches (t_F = 20 s) of the seed protocol with the band thermal model: the tests' grid.
#   mdep sweep configs/grids/tiny.yaml --out out/sweep-tiny
scenario: seed
set:
  launch.t_final_s: 20.0
  solver.rtol: 1.0e-8
thermal: {model: band}
grid:
  model.convention: [einstein, seed]
  ground_mirror.cutoff_ratio: {start: 0.4, stop: 0.7, num: 4}
