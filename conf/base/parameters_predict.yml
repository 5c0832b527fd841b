# kedro run --pipeline=predict: the trained model on LQ-only frames (data/01_raw/lq_frames).
predict:
  mask: lq  # lq: the LQ-only mask (dataset.lq_mask) feeds a model with a mask channel (train.input_mask hq
            # or lq), and places a refinement head: a model without a mask channel but with a head (conf/base's)
            # denoises the mask's bounding box only; none: the whole frame (refuses a model with a mask channel)
  previews: 3  # side-by-side PNGs of the first frames in data/08_reporting/predict
