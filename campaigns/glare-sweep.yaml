# Outdoor pickup against sun glare, with rendered images (the glare acts on pixels): the
# spot's peak brightness from none to saturating, at a random place in the upper image.
# Rendered perception is about 25 times slower than model mode: a few hundred trials.
name: glare-sweep
mission: ../missions/pickup-outdoor.yaml
trials: 20
seed: 5
perception: rendered
parameters:
  - path: camera.glare.center_px[0]
    uniform: {low: 100, high: 540}
  - path: camera.glare.center_px[1]
    uniform: {low: 40, high: 240}
sweep:
  - path: glare_peak_grey
    values: [0, 60, 120, 180]   # grey levels added at the spot's centre
