name: outdoor-waves
description: recorded by `quadboat record datasets/missions/outdoor-waves.yaml --every 2 --format jpg --quality 80` (seed 3)
tag_family: tag36h11
tags:
- id: 0
  size_m: 0.12
target_id: 0
