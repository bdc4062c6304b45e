"""Hand-made features (thesis 2.3): SIFT keypoints and matching, a dense-SIFT bag of visual
words and HOG, each with a linear SVM (OpenCV for the features, scikit-learn for the rest)."""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np
from sklearn.cluster import MiniBatchKMeans
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.linear_model import SGDClassifier


def grey(img: np.ndarray) -> np.ndarray:
    """RGB uint8 to grey uint8 (grey input passes through)."""
    return img if img.ndim == 2 else cv2.cvtColor(img, cv2.COLOR_RGB2GRAY)


def sift_keypoints(img: np.ndarray, n_features: int = 0):
    """SIFT keypoints and 128-d descriptors of an image (Lowe 2004), OpenCV's implementation."""
    sift = cv2.SIFT_create(nfeatures=n_features)
    return sift.detectAndCompute(grey(img), None)


def match_views(a: np.ndarray, b: np.ndarray, ratio: float = 0.75, ransac_px: float = 5.0) -> dict:
    """Match SIFT descriptors of two images with Lowe's ratio test and fit a homography with
    RANSAC.  Returns keypoints, good matches, the homography (or None) and the inlier mask."""
    kp_a, des_a = sift_keypoints(a)
    kp_b, des_b = sift_keypoints(b)
    good = []
    if des_a is not None and des_b is not None and len(des_a) >= 2 and len(des_b) >= 2:
        for pair in cv2.BFMatcher(cv2.NORM_L2).knnMatch(des_a, des_b, k=2):
            if len(pair) == 2 and pair[0].distance < ratio * pair[1].distance:
                good.append(pair[0])
    H, inliers = None, np.zeros(len(good), bool)
    if len(good) >= 4:
        src = np.float32([kp_a[m.queryIdx].pt for m in good]).reshape(-1, 1, 2)
        dst = np.float32([kp_b[m.trainIdx].pt for m in good]).reshape(-1, 1, 2)
        H, mask = cv2.findHomography(src, dst, cv2.RANSAC, ransac_px)
        if mask is not None:
            inliers = mask.ravel().astype(bool)
    return {"keypoints_a": kp_a, "keypoints_b": kp_b, "matches": good, "homography": H, "inliers": inliers}


def dense_sift(img: np.ndarray, step: int = 8, size: float = 12.0, side: int = 128) -> np.ndarray:
    """SIFT descriptors on a regular grid (dense SIFT) of the image resized to ``side`` px."""
    g = cv2.resize(grey(img), (side, side), interpolation=cv2.INTER_AREA)
    half = int(size // 2)
    kps = [cv2.KeyPoint(float(x), float(y), size) for y in range(half, side - half + 1, step)
           for x in range(half, side - half + 1, step)]
    _, des = cv2.SIFT_create().compute(g, kps)
    return des if des is not None else np.zeros((0, 128), np.float32)


def hog_features(img: np.ndarray, side: int = 64) -> np.ndarray:
    """HOG (scikit-image; OpenCV 5 dropped its HOG) of the image resized to ``side`` px:
    8 x 8-pixel cells, 2 x 2-cell blocks, 9 orientations, L2-Hys block normalisation."""
    from skimage.feature import hog

    g = cv2.resize(grey(img), (side, side), interpolation=cv2.INTER_AREA)
    return hog(g, orientations=9, pixels_per_cell=(8, 8), cells_per_block=(2, 2), block_norm="L2-Hys",
               feature_vector=True).astype(np.float32)


@dataclass
class BagOfVisualWords:
    """Dense SIFT descriptors quantised by a k-means codebook into normalised word histograms."""

    n_words: int = 200
    step: int = 8
    size: float = 12.0
    max_descriptors: int = 20000
    seed: int = 0
    codebook: MiniBatchKMeans | None = field(default=None, repr=False)

    def descriptors(self, images: np.ndarray) -> list[np.ndarray]:
        return [dense_sift(im, self.step, self.size) for im in images]

    def fit(self, descriptors: list[np.ndarray]) -> "BagOfVisualWords":
        rng = np.random.default_rng(self.seed)
        alld = np.concatenate([d for d in descriptors if len(d)])
        if len(alld) > self.max_descriptors:
            alld = alld[rng.choice(len(alld), self.max_descriptors, replace=False)]
        self.codebook = MiniBatchKMeans(self.n_words, random_state=self.seed, n_init=3, batch_size=2048).fit(alld)
        return self

    def transform(self, descriptors: list[np.ndarray]) -> np.ndarray:
        if self.codebook is None:
            raise RuntimeError("fit the codebook first")
        out = np.zeros((len(descriptors), self.n_words), np.float32)
        for i, d in enumerate(descriptors):
            if len(d):
                words = self.codebook.predict(d.astype(np.float32))
                h = np.bincount(words, minlength=self.n_words).astype(np.float32)
                out[i] = np.sqrt(h / h.sum())  # Hellinger (square-root) normalisation
        return out


def linear_svm(c: float = 1.0, seed: int = 0, epochs: int = 15):
    """Standardise, then a linear SVM (hinge loss, one-vs-rest) trained by averaged SGD.

    LiblinearSVC did not converge in minutes on 1764-d HOG features here; SGD on the same
    objective (regularisation ``alpha = 1 / (C n)``-like, here ``1e-3 / C``) takes seconds."""
    return make_pipeline(StandardScaler(), SGDClassifier(loss="hinge", alpha=1e-3 / c, max_iter=epochs, tol=None,
                                                         average=True, random_state=seed))
