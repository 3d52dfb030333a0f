#!/usr/bin/env python3
"""List the layers that independent OpenEXR readers see in relight basis files.

Usage (in a venv):  pip install OpenEXR OpenImageIO
                    python tools/exr_layers.py BASIS.exr [MORE.exr ...]

For every file and every reader it prints, per part, the part's name, size and the layers it
shows, a layer being what the reader groups under one channel-name prefix (OpenEXR's Python
binding groups `light.key.R/G/B` into the layer `light.key`; OpenImageIO lists channel names,
grouped here by the same rule). It exits non-zero if a reader cannot open a file, or if the two
readers disagree on the layers of any part, so it can serve as a check as well as a listing.
"""
import sys


def layers_of(channel_names):
    """Layer names in first-seen order: the channel name up to its last '.', or '' for R/G/B."""
    seen = []
    for name in channel_names:
        layer = name.rsplit(".", 1)[0] if "." in name else ""
        if layer not in seen:
            seen.append(layer)
    return seen


def with_openexr(path):
    import OpenEXR

    parts = []
    with OpenEXR.File(path, separate_channels=True) as f:
        for p in f.parts:
            parts.append((p.name(), (p.width(), p.height()), sorted(layers_of(p.channels.keys()))))
    return parts


def with_openimageio(path):
    import OpenImageIO as oiio

    image = oiio.ImageInput.open(path)
    if image is None:
        raise RuntimeError(oiio.geterror())
    parts, sub = [], 0
    while True:
        spec = image.spec()
        name = spec.getattribute("oiio:subimagename") or ""
        parts.append((name, (spec.width, spec.height), sorted(layers_of(spec.channelnames))))
        sub += 1
        if not image.seek_subimage(sub, 0):
            break
    image.close()
    return parts


def main(paths):
    failed = False
    for path in paths:
        seen = {}
        for reader, read in (("OpenEXR", with_openexr), ("OpenImageIO", with_openimageio)):
            try:
                seen[reader] = read(path)
            except Exception as e:  # a reader that cannot open the file is the finding
                print(f"{path}: {reader} cannot read it: {e}")
                failed = True
                continue
            print(f"{path}: {reader}: {len(seen[reader])} part(s)")
            for name, (w, h), layers in seen[reader]:
                shown = ", ".join(l or "(R, G, B)" for l in layers)
                print(f"  part '{name}' {w}x{h}: {len(layers)} layer(s): {shown}")
        if len(seen) == 2 and seen["OpenEXR"] != seen["OpenImageIO"]:
            print(f"{path}: the readers disagree")
            failed = True
    return 1 if failed else 0


if __name__ == "__main__":
    if len(sys.argv) < 2:
        print(__doc__)
        sys.exit(2)
    sys.exit(main(sys.argv[1:]))
