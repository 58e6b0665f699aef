# expect-line: 3
# expect: must be a mapping
- {class: Constant}
