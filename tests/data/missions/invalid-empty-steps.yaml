# expect: steps @ 4
name: empty-steps
seed: 3
steps: []
