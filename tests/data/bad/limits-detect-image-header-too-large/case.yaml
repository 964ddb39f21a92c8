what: >-
  `detect` decoded a small PNG whose header claims 20000 x 20000 px whole (1.49 GB)
class: limits
args: [detect, big.png]
exit: 2
stderr: ["big.png: too_large", "20000 x 20000 px", "not decoded"]
