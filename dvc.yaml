stages:
  ingest:
    cmd: ringside ingest --raw ${data.raw} --out ${data.interim}
    deps:
      - ${data.raw}
      - pipeline/ingest.py
      - pipeline/bvh.py
      - pipeline/skeleton.py
      - pipeline/take.py
    params:
      - skeletons
      - ingest.strict
    outs:
      - ${data.interim}/frames
    metrics:
      - ${data.interim}/ingest_report.json:
          cache: false
