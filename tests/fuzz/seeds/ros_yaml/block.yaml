---
# a comment
image: "/abs/map.pgm"  # quoted
resolution: 1
origin:
  - 0
  - -3.5e1
  - 0
negate: true
occupied_thresh: '1'
free_thresh: 0
extra: [a, b]
...
