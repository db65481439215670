# yamllint configuration for deploy/ (deploy/ci.sh runs: yamllint --strict -c deploy/yamllint.yaml deploy)
extends: default
ignore: |
  node_modules/
rules:
  line-length:
    max: 110
  document-start: disable
  truthy:
    check-keys: false
  comments:
    min-spaces-from-content: 1
