- id: dcml-check
  name: dcml-check
  description: Check DCML robot models (syntax, names, equations) with dcml-check.
  entry: dcml-check
  language: python
  files: \.dcml$
  types: [text]
- id: dcml-fmt
  name: dcml fmt
  description: Rewrite DCML files in canonical layout (like black and ruff-format, the hook fails when it changed a file; stage the result and commit again).
  entry: dcml fmt
  language: python
  files: \.dcml$
  types: [text]
