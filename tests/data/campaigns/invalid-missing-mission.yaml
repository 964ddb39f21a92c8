# expect: cannot read the file @ 3
name: bad
mission: no-such-mission.yaml
trials: 2
