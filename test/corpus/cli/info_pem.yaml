description: info of a private key
kind: cli
input:
  args:
  - info
  - '{key.pem}'
  files:
    key.pem: '-----BEGIN RSA PRIVATE KEY-----

      MIIEowIBAAKCAQEA7bq9ZxSECRETtoken_9f8e7d6c5b4aQWERTYUIOPASDFGH

      aGVsbG9oZWxsb2hlbGxvaGVsbG8KSECRETtoken_9f8e7d6c5b4a

      -----END RSA PRIVATE KEY-----

      '
expect:
  error: DefinitionError
  exit: 2
  match: expected a mapping
smoke: true
