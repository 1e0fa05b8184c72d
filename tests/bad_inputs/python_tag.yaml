version: 1
doc: !!python/object:os.system "echo hi"
