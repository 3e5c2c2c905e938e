# Every tunable number of the pipeline, grouped by stage. dvc.yaml references them key by key.
data:
  raw: data/raw            # take folders (take.yaml + BVH files); point at your own captures
  interim: data/interim

ingest:
  strict: false            # true: the first bad take fails the stage instead of being reported

# Joint maps for rigs the name matcher cannot map: canonical joint -> the rig's joint name.
# Name one in a take.yaml with `skeleton: <name>`. Unlisted canonical joints are matched by name.
skeletons:
  example_rig:
    pelvis: Hips
