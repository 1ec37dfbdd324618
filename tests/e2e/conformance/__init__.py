"""The conformance suite (issue 13): a package, so its conftest and modules do not shadow the e2e
tests' own `conftest` one level up."""
