what: >-
  a configuration file over 16 MiB is refused from its size, unread (here a sparse file)
class: limits
sparse: {big.yaml: 16777217}
args: [check, big.yaml]
exit: 2
stderr: ["big.yaml:(whole file)", "larger than the 16 MiB"]
