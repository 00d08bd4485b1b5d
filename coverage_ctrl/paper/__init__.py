"""The seed paper's claims ledger and the experiments behind it."""
