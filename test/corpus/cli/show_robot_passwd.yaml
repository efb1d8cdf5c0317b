description: show with a password file as the robot (round-2 entry point)
kind: cli
input:
  args:
  - show
  - '{passwd}'
  - --out
  - '{robot.png}'
  files:
    passwd: 'root:x:0:0:root:/root:/bin/bash

      daemon:x:1:1:daemon:/usr/sbin:/usr/sbin/nologin

      alice:SECRETtoken_9f8e7d6c5b4a:1000:1000:Alice Example:/home/alice:/bin/bash

      '
expect:
  error: DefinitionError
  exit: 2
  match: expected a mapping
