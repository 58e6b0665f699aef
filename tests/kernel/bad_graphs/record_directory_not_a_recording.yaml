# record-into: occupied
# expect-where: RECORD
# expect: exists and is not a recording, --overwrite
modules:
  c: {class: Counter}
record: [c.y]
