# The second virtual Nafion: its spectrum calibrated to the paper's DMA numbers only
# (claims 1-3 and eq. 10; smpvisco.synthetic.calibration, data/reference/
# virtual_nafion_paper_dma.yaml), so that the strip and membrane claims 4-8 are predictions.
# Merged over config.yaml: the paper's layer, protocols and stages stay as they are; only
# the data, the truth and the configuration name (the stability checks recorded on the
# default specimen do not apply) change.
# Used as `snakemake -j2 --directory runs/paper_dma --configfile tests/config.virtual_nafion_paper_dma.yaml`.
dataset:
  name: virtual_nafion_paper_dma
  path: data/raw/virtual_nafion_paper_dma/relaxation
  temperature_sweep: data/raw/virtual_nafion_paper_dma/temperature_sweep.csv
evaluation:
  truth: data/reference/virtual_nafion_paper_dma.yaml
report:
  configuration: virtual_nafion_paper_dma
