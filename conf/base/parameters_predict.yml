# kedro run --pipeline=predict: the trained model on LQ-only frames (data/01_raw/lq_frames).
predict:
  mask: lq  # lq: the LQ-only mask (dataset.lq_mask) feeds a model with a mask channel (train.input_mask hq
            # or lq); none: refuse such a model. A model without one (conf/base's) denoises the whole frame
  previews: 3  # side-by-side PNGs of the first frames in data/08_reporting/predict
