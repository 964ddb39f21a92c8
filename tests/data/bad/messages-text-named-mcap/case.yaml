what: >-
  a text file named .mcap was reported as "the bag has no channels"
class: messages
args: [replay, notes.mcap, --out, out, --quiet]
exit: 2
stderr: ["notes.mcap", "not an MCAP file"]
