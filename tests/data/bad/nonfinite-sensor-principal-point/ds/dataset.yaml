name: tiny
description: three 64x48 grey frames
tag_family: tag36h11
tags:
- id: 0
  size_m: 0.12
target_id: 0
