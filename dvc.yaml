stages:
  synth:
    # The default data: seeded synthetic paired takes with their truth (ignored by ingest
    # when params point data.raw at your own captures).
    cmd: ringside synth --out data/raw --labels ${data.labels}
    deps:
      - pipeline/synth
      - pipeline/bvh.py
    params:
      - synth
    outs:
      - data/raw
      - ${data.labels}/seed_labels.parquet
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
