name: indoor-approach
description: recorded by `quadboat record datasets/missions/indoor-approach.yaml --every 2 --format jpg --quality 80` (seed 7)
tag_family: tag36h11
tags:
- id: 0
  size_m: 0.12
target_id: 0
