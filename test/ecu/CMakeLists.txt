# ECU controller tests.
