# expect: on_failure.retry.from @ 8
name: retry-from-later-step
steps:
  - name: go
    approach: {point_m: [4.0, 3.0]}
    on_failure:
      retry:
        from: hold
        times: 2
  - name: hold
    wait: {duration_s: 1}
