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
  features:
    cmd: ringside features --interim ${data.interim}
    deps:
      - ${data.interim}/frames
      - pipeline/features.py
    outs:
      - ${data.interim}/features
  segment:
    cmd: ringside segment --interim ${data.interim} --labels ${data.labels}
    deps:
      - ${data.interim}/features
      - ${data.labels}/seed_labels.parquet
      - pipeline/segmentation.py
      - pipeline/actions.py
      - pipeline/labels.py
    params:
      - segment
    outs:
      - ${data.interim}/segments.parquet
  cluster:
    cmd: ringside cluster --interim ${data.interim} --labels ${data.labels} --out data/curated
    deps:
      - ${data.interim}/features
      - ${data.interim}/frames
      - ${data.interim}/segments.parquet
      - ${data.labels}/seed_labels.parquet
      - pipeline/clustering.py
      - pipeline/descriptors.py
      - pipeline/actions.py
    params:
      - cluster
      - taxonomy
    outs:
      - data/curated/actions.parquet
  interactions:
    cmd: ringside interactions --interim ${data.interim} --curated data/curated
    deps:
      - data/curated/actions.parquet
      - ${data.interim}/frames
      - pipeline/interactions.py
    params:
      - interactions
    outs:
      - data/curated/responses.parquet
      - data/curated/offense_defense.parquet
      - data/curated/plots/delays.html
    plots:
      - data/curated/plots/delays.csv:
          cache: false
          template: stacked_delays
          x: delay_s
          y: count
  metrics:
    cmd: ringside metrics --raw ${data.raw} --interim ${data.interim} --curated data/curated --labels ${data.labels}
    deps:
      - data/curated/actions.parquet
      - data/curated/responses.parquet
      - ${data.raw}
      - pipeline/metrics.py
      - pipeline/stages.py
    params:
      - segment
      - cluster
      - metrics
    metrics:
      - data/curated/metrics.json:
          cache: false
