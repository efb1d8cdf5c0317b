description: replay of a private key as a bag
kind: cli
input:
  args:
  - replay
  - '{key.mcap}'
  files:
    key.mcap: '-----BEGIN RSA PRIVATE KEY-----

      MIIEowIBAAKCAQEA7bq9ZxSECRETtoken_9f8e7d6c5b4aQWERTYUIOPASDFGH

      aGVsbG9oZWxsb2hlbGxvaGVsbG8KSECRETtoken_9f8e7d6c5b4a

      -----END RSA PRIVATE KEY-----

      '
expect:
  error: BagError
  exit: 2
  match: not an MCAP file
