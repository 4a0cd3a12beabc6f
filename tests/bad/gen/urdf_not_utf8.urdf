<?xml version="1.0"?>
<!-- Written by touchfit from the arm model `Barrett WAM 7-DOF (wam7w)`.
     Frames: link k is DH frame k-1 turned by q_k; DH frame k is link k+1 at q_k+1 = 0;
     DH frame 7 (ÿþ