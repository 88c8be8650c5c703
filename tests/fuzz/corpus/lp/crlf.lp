2
x.jpg 1e-3 0 1
y.jpg 0 1 1
