name: x
note: café
