description: a private key
kind: bag
input:
  recipe:
    bytes: '-----BEGIN RSA PRIVATE KEY-----

      MIIEowIBAAKCAQEA7bq9ZxSECRETtoken_9f8e7d6c5b4aQWERTYUIOPASDFGH

      aGVsbG9oZWxsb2hlbGxvaGVsbG8KSECRETtoken_9f8e7d6c5b4a

      -----END RSA PRIVATE KEY-----

      '
  options: {}
expect:
  error: BagError
  match: not an MCAP file
  exit: 2
