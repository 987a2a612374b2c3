# Bridge tests.
