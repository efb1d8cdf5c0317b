description: two legs for three DOF
kind: definition
input:
  robot: 3RRR
  replace:
  - - "  - base: {position: [\"rb*cos(4*pi/3)\", \"rb*sin(4*pi/3)\", 0], euler: [0, 0, \"4*pi/3\"]}\n    coupling:\
      \ [\"rp*cos(4*pi/3)\", \"rp*sin(4*pi/3)\", 0]\n    active_joint: 1\n    ik_seed: [2.3, 1.86]\n"
    - ''
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: actuated legs
