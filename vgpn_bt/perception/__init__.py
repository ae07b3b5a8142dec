"""Perception: the pose network (torch) -> people with COCO-18 keypoints."""
