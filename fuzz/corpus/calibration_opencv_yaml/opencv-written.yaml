%YAML:1.0
---
nan: .Nan
mnan: .Nan
inf: -.Inf
quoted: "with \"quotes\" and: colon # hash"
number_text: "123"
empty_text: ""
m: !!opencv-matrix
   rows: 2
   cols: 2
   dt: d
   data: [ .Nan, .Nan, .Nan, .Nan ]
block_seq:
   -
      a: 1
      b: two
   - [ 1, 2 ]
flow_map: { x:41, y:227 }
