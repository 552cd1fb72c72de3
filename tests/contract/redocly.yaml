# Redocly CLI's recommended rules with every warning an error (tests/contract/CMakeLists.txt).
extends:
  - recommended-strict
