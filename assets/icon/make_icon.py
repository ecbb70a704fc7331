"""Draws caustics.png, the application's icon (256×256 RGBA): a glass ball on a table,
its shadow, and the bright caustic the glass focuses into that shadow.

Run once by hand (`python3 make_icon.py`, Pillow); the PNG is committed and embedded in
the binary, so neither a build nor `caustics install-desktop` needs Python.
"""
from PIL import Image, ImageDraw, ImageFilter

S = 1024  # drawn 4× larger, then reduced: smooth edges


def main():
    img = Image.new("RGBA", (S, S), (0, 0, 0, 0))
    d = ImageDraw.Draw(img)
    # The tile: a rounded square, dark evening blue over a warm table.
    d.rounded_rectangle([24, 24, S - 24, S - 24], radius=200, fill=(34, 44, 70, 255))
    d.rounded_rectangle([24, 560, S - 24, S - 24], radius=200, fill=(120, 92, 66, 255))
    d.rectangle([24, 560, S - 24, 760], fill=(120, 92, 66, 255))
    # The shadow, cast to the lower right.
    shadow = Image.new("L", (S, S), 0)
    ImageDraw.Draw(shadow).ellipse([380, 600, 900, 800], fill=150)
    shadow = shadow.filter(ImageFilter.GaussianBlur(18))
    img.paste((40, 28, 20, 255), (0, 0), shadow)
    # The caustic: a bright core inside the shadow, with a soft glow.
    glow = Image.new("L", (S, S), 0)
    ImageDraw.Draw(glow).ellipse([520, 640, 820, 770], fill=200)
    glow = glow.filter(ImageFilter.GaussianBlur(40))
    img.paste((255, 214, 140, 255), (0, 0), glow)
    core = Image.new("L", (S, S), 0)
    ImageDraw.Draw(core).ellipse([600, 672, 760, 738], fill=255)
    core = core.filter(ImageFilter.GaussianBlur(10))
    img.paste((255, 250, 225, 255), (0, 0), core)
    # The glass ball: translucent, a darker rim, a highlight.
    ball = Image.new("RGBA", (S, S), (0, 0, 0, 0))
    b = ImageDraw.Draw(ball)
    b.ellipse([230, 250, 610, 630], fill=(170, 210, 240, 110), outline=(210, 235, 255, 230), width=18)
    b.ellipse([300, 310, 400, 390], fill=(255, 255, 255, 220))
    img = Image.alpha_composite(img, ball)
    # Back to the tile's shape (the glow must not leave it).
    mask = Image.new("L", (S, S), 0)
    ImageDraw.Draw(mask).rounded_rectangle([24, 24, S - 24, S - 24], radius=200, fill=255)
    img.putalpha(mask)
    img.resize((256, 256), Image.LANCZOS).save("caustics.png", optimize=True)


if __name__ == "__main__":
    main()
