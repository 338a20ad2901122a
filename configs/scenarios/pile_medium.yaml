# Paper Fig 11: a pile of 100 medium particles poured at random into a 100 x 100 container.
name: pile_medium
description: 100 medium particles poured, 100 x 100, no excitation
container:
  width: 100
  height: 100
  headroom: 10
  profile: {shape: uniform, amplitude: 0}
particles:
  - {species: medium, count: 100}
initial: {method: pour, pour_rate: 1}
cycles: 0
