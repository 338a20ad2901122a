# A point-poured pile: small grains released one per sub-step from a source one column wide
# at the centre of a wide container; the flanks are what the surface-flow rule leaves
# (docs/model.md, Surface flow), not built in.
name: pile_cone
description: 2500 small particles poured from a 1-column source at the centre, 120 x 70
container:
  width: 120
  height: 70
  headroom: 10
  profile: {shape: uniform, amplitude: 0}
particles:
  - {species: small, count: 2500}
initial: {method: pour, pour_rate: 1, pour_width: 1}
cycles: 0
