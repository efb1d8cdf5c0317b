description: an INI file
kind: definition
input: '[default]

  aws_access_key_id = AKIASECRETtoken_9f8e7d6c5b4a

  aws_secret_access_key = SECRETtoken_9f8e7d6c5b4a

  '
expect:
  error: DefinitionError
  exit: 2
  match: not valid YAML
