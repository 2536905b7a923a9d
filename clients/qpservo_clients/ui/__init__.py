"""`qpservo ui`: the point-and-click web page (paper Fig. 2/5/11) over the public contract."""
