description: billion laughs
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'ik_seed: [2.3, 1.86]'
    - 'ik_seed: *a8'
  append: ''
  prepend: "bomb:\n  a0: &a0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]\n  a1: &a1 [*a0, *a0, *a0, *a0, *a0,\
    \ *a0, *a0, *a0, *a0]\n  a2: &a2 [*a1, *a1, *a1, *a1, *a1, *a1, *a1, *a1, *a1]\n  a3: &a3 [*a2, *a2, *a2, *a2,\
    \ *a2, *a2, *a2, *a2, *a2]\n  a4: &a4 [*a3, *a3, *a3, *a3, *a3, *a3, *a3, *a3, *a3]\n  a5: &a5 [*a4, *a4, *a4,\
    \ *a4, *a4, *a4, *a4, *a4, *a4]\n  a6: &a6 [*a5, *a5, *a5, *a5, *a5, *a5, *a5, *a5, *a5]\n  a7: &a7 [*a6, *a6,\
    \ *a6, *a6, *a6, *a6, *a6, *a6, *a6]\n  a8: &a8 [*a7, *a7, *a7, *a7, *a7, *a7, *a7, *a7, *a7]\n"
expect:
  error: DefinitionError
  exit: 2
  match: unknown key
