image: nowhere.png
resolution: 1
