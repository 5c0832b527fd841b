import numpy as np
import pytest
import zarr

from depth_denoise.frames import Frame, FrameStore, FrameStream, write_frame_store
from depth_denoise.geometry import Camera

CAMERA = Camera(width=8, height=6, fx=5.0, fy=5.0, cx=4.0, cy=3.0)


def frames(count: int, seed: int = 0, with_mask: bool = False) -> list[Frame]:
    rng = np.random.default_rng(seed)
    made = []
    for _ in range(count):
        depth = rng.uniform(300, 900, CAMERA.shape).astype(np.float32)
        depth[0, 0] = np.nan
        made.append(Frame(
            lq_rgb=rng.integers(0, 256, (*CAMERA.shape, 3), dtype=np.uint8), lq_depth=depth,
            hq_rgb=rng.integers(0, 256, (*CAMERA.shape, 3), dtype=np.uint8), hq_depth=depth + 1,
            mask=rng.random(CAMERA.shape) < 0.5 if with_mask else None,
        ))
    return made


def stream(items, ids=None, with_mask=False) -> FrameStream:
    ids = ids if ids is not None else [f"f{i}" for i in range(len(items))]
    return FrameStream(frame_ids=ids, lq_camera=CAMERA, extrinsic=np.eye(4), frames=iter(items), with_mask=with_mask)


def test_store_matches_the_data_contract(tmp_path):
    written = frames(3, with_mask=True)
    write_frame_store(tmp_path / "frames.zarr", stream(written, with_mask=True))
    group = zarr.open_group(tmp_path / "frames.zarr", mode="r")
    assert group.metadata.zarr_format == 3
    expected = {"lq_rgb": ((3, 6, 8, 3), np.uint8), "hq_rgb": ((3, 6, 8, 3), np.uint8),
                "lq_depth": ((3, 6, 8), np.float32), "hq_depth": ((3, 6, 8), np.float32), "mask": ((3, 6, 8), bool)}
    for key, (shape, dtype) in expected.items():
        assert group[key].shape == shape and group[key].dtype == dtype
        assert group[key].chunks == (1, *shape[1:])
    assert group.attrs["frame_ids"] == ["f0", "f1", "f2"]
    assert group.attrs["lq_camera"] == CAMERA.to_dict()
    assert group.attrs["extrinsic"] == np.eye(4).tolist()
    store = FrameStore(tmp_path / "frames.zarr")
    assert len(store) == 3 and store.lq_camera == CAMERA and store.index("f1") == 1
    for got, want in zip(store, written, strict=True):
        for key, values in want.arrays().items():
            np.testing.assert_array_equal(getattr(got, key), values)


def test_a_failed_write_leaves_the_previous_store_and_a_rerun_replaces_it(tmp_path):
    path = tmp_path / "frames.zarr"
    write_frame_store(path, stream(frames(2, seed=1)))

    def crashing():
        yield from frames(1, seed=2)
        raise RuntimeError("killed midway")

    with pytest.raises(RuntimeError):
        write_frame_store(path, FrameStream(["a", "b"], CAMERA, np.eye(4), crashing()))
    store = FrameStore(path)  # still the complete first store
    assert store.frame_ids == ["f0", "f1"]
    np.testing.assert_array_equal(store[0].lq_depth, frames(2, seed=1)[0].lq_depth)
    write_frame_store(path, stream(frames(3, seed=3)))
    assert FrameStore(path).frame_ids == ["f0", "f1", "f2"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["frames.zarr"]


def test_a_store_killed_before_its_first_completion_is_not_a_store(tmp_path):
    with pytest.raises(RuntimeError):
        write_frame_store(tmp_path / "frames.zarr",
                          FrameStream(["a"], CAMERA, np.eye(4), (_ for _ in ()).throw(RuntimeError("kill"))))
    with pytest.raises(FileNotFoundError, match="no frame store"):
        FrameStore(tmp_path / "frames.zarr")


def test_stream_and_ids_must_agree(tmp_path):
    with pytest.raises(ValueError, match="yielded 1 frames for 2 ids"):
        write_frame_store(tmp_path / "s.zarr", stream(frames(1), ids=["a", "b"]))
    with pytest.raises(ValueError, match="more frames than its 1 ids"):
        write_frame_store(tmp_path / "s.zarr", stream(frames(2), ids=["a"]))
    wrong = Frame(lq_rgb=np.zeros((6, 8, 3), np.uint8), lq_depth=np.zeros((5, 8), np.float32),
                  hq_rgb=np.zeros((6, 8, 3), np.uint8), hq_depth=np.zeros((6, 8), np.float32))
    with pytest.raises(ValueError, match="frame a lq_depth has shape"):
        write_frame_store(tmp_path / "s.zarr", stream([wrong], ids=["a"]))
    assert not (tmp_path / "s.zarr").exists()


def test_a_store_pickles_as_its_path_and_reopens(tmp_path):
    import pickle

    write_frame_store(tmp_path / "frames.zarr", stream(frames(2, with_mask=True), with_mask=True))
    store = FrameStore(tmp_path / "frames.zarr")
    copy = pickle.loads(pickle.dumps(store))
    assert copy._group is None and copy.frame_ids == store.frame_ids  # no zarr handle travels
    np.testing.assert_array_equal(copy[1].mask, store[1].mask)


def test_a_store_at_an_fsspec_url_is_written_in_place_and_read_like_a_local_one(tmp_path):
    """fsspec's in-memory filesystem stands in for an object store (s3://): no rename there."""
    import fsspec

    from depth_denoise.datasets import FrameStoreDataset
    from depth_denoise.frames.store import FrameTasks
    from depth_denoise.parallel import Parallel

    written = frames(3, seed=4, with_mask=True)
    write_frame_store(tmp_path / "local.zarr", stream(written, with_mask=True))
    url = "memory://stores/frames.zarr"
    dataset = FrameStoreDataset(filepath=url)
    assert not dataset.exists()
    tasks = FrameTasks(written.__getitem__, [0, 1, 2], Parallel(1))  # each task writes its frame's chunks
    dataset.save(FrameStream(["f0", "f1", "f2"], CAMERA, np.eye(4), tasks=tasks, with_mask=True))
    assert dataset.exists() and not fsspec.filesystem("memory").exists("/stores/.frames.zarr.partial")
    local, remote = FrameStore(tmp_path / "local.zarr"), dataset.load()
    assert remote.path == url and remote.frame_ids == local.frame_ids and remote.store_id == local.store_id
    for ours, theirs in zip(local, remote, strict=True):
        for key, values in ours.arrays().items():
            np.testing.assert_array_equal(values, theirs.arrays()[key])
    zarr.open_group("memory://stores/killed.zarr", mode="w", zarr_format=3)  # a run killed before its attrs
    with pytest.raises(ValueError, match="attrs lack frame_ids.*did not finish: rerun its stage"):
        FrameStore("memory://stores/killed.zarr")
    with pytest.raises(FileNotFoundError, match="no frame store here"):
        FrameStore("memory://stores/absent.zarr")
