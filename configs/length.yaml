# Hu 2025 section 4.2: cable length sweep.  The paper does not state the current of this
# series; we use 0.0809 m/s, the largest of section 4.1, because the paper's L = 12 m case of
# section 4.2 (irregular orbit, amplitude below the 14 m one) is compared with section 4.1's
# largest-response case and 0.0809 m/s is the only velocity at which it reports a figure-8.
name: length
case: paper.yaml
set:
  current.velocity: 0.0809
sweep:
  mode: grid
  params:
    cable.length: [12.0, 14.0, 16.0]
