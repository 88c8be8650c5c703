3
a.png 0 0 1
b.png 0.5 0 0.8
c.png 0 -0.5 0.8
