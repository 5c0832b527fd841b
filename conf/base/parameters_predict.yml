# kedro run --pipeline=predict: the trained model on LQ-only frames (data/01_raw/lq_frames).
predict:
  mask: lq  # lq: the LQ-only mask (dataset.lq_mask) feeds a model with a mask channel; none: a model
            # trained with train.input_mask none denoises the whole frame
  previews: 3  # side-by-side PNGs of the first frames in data/08_reporting/predict
