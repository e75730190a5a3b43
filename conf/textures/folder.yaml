# Any folder of images, searched recursively (e.g. MS-COCO train2017): textures=folder textures.root=PATH
kind: folder
root: ???
min_size: 64   # files smaller than this on a side are skipped (counted and reported)
